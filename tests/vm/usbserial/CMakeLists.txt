# usbserial: the libserialport transport on QEMU's FTDI adapter (ftdi_sio) in the VM, the simulator on the host end.
add_executable(vm_serial_stream vm_serial_stream.cpp)
target_link_libraries(vm_serial_stream PRIVATE imurt::pipeline)
imurt_project_options(vm_serial_stream)
imurt_add_vm_test(NAME vm_usbserial SOURCES usbserial_test.cpp LIBS imurt::core LABELS usbserial TIMEOUT 900)
target_compile_definitions(vm_usbserial PRIVATE IMURT_VM_STREAM="$<TARGET_FILE:vm_serial_stream>"
                                               IMURT_UDEV_RULE="${PROJECT_SOURCE_DIR}/tools/imurtd/systemd/99-imurt.rules")
add_dependencies(vm_usbserial vm_serial_stream)
# Figures (not a test): command round trips with the FTDI latency timer at 16 ms and 1 ms (docs/driver.md).
imurt_add_vm_program(NAME vm_serial_latency SOURCES vm_serial_latency.cpp)
target_compile_definitions(vm_serial_latency PRIVATE IMURT_VM_STREAM="$<TARGET_FILE:vm_serial_stream>")
add_dependencies(vm_serial_latency vm_serial_stream)
