"""Small helpers every layer may use and that use none: the commands' errors and exit
statuses (`errors`), results folders (`folders`), argument checks (`checks`), spectra
(`spectra`) and where the data files are (`_paths`).
"""
