"""What the user gets: tables, summary text, plots, rerun recordings."""
