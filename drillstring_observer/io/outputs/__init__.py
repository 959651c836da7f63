"""The analysis' outputs: CSVs, summary.json, results.mcap, the report figure, the console, the output folder."""
