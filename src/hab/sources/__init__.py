"""hab.sources: the raw data, as it comes from each service or the offline nature run.

Holds ERA5 (`era5`), the sounding services (`uwyo`, `iastate`, `igra2`) and their common canonical
form (`soundings`), held-file import, the offline source, the add-only store and the download plan.

May import: hab.core.
"""
