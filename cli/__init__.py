"""lyodrum command line: argument parsing and printing only."""
