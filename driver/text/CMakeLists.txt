# driver/text: number formatting (shortest round-trip text, the YAML flavour PyYAML reads as a float, printf into a
# std::string) and YAML reading/writing over yaml-cpp with "file:line:column: key: what" errors. In driver/ so that
# every layer (firmware_sim included) may use it; no real-time code uses it.
imurt_add_component(NAME text DEPS imurt::core yaml-cpp)
