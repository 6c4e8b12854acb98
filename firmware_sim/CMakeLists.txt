# firmware_sim/: the device side: sim, a simulated IG1 speaking LPBUS.
imurt_add_subfolders()
