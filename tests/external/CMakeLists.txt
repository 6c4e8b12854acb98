imurt_add_subfolders()
