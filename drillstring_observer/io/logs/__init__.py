"""Reading logs: the field map, the log formats (sources), aligned signals, salvage of damaged bags."""
