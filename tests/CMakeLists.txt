# Tiers are folders and ctest labels: unit (pure), replay (recorded bytes), hil (simulator on a pty),
# external (real third-party data from ../shared). 'threaded' marks what the TSan pass runs.
imurt_add_subfolders()
