# calib/: pure math over samples: models and correctors, calibration methods, Allan variance, file formats.
imurt_add_subfolders()
