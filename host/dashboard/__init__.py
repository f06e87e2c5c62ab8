"""The live dashboard (docs/dashboard.md): a Bokeh server in its own process that follows a
recording's TDMS file, with a small channel from the recorder for what is not in the file yet."""
