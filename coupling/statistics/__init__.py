"""Contact statistics: from DEM samples (calibration), their file, provisional statistics."""
