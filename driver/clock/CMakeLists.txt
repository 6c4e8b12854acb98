# driver/clock: sensor time -> host clock mapping (lower-envelope fit, gaps, resets). Pure; serial and CAN sources.
imurt_add_component(NAME clock DEPS imurt::core)
