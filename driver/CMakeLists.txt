# driver/: bytes in, raw timestamped samples out. Never sees calibration.
# Components: core/ (sample types, time), lpbus/ (codec), ring/ (SPSC ring), rt/ (real-time loop), io/ (transports,
# device session, clock mapping, captures). Each folder adds itself.
imurt_add_subfolders()
