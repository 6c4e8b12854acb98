# usbserial: the libserialport transport on QEMU's FTDI adapter (ftdi_sio) in the VM, the simulator on the host end.
add_executable(vm_serial_stream vm_serial_stream.cpp)
target_link_libraries(vm_serial_stream PRIVATE imurt::pipeline)
imurt_project_options(vm_serial_stream)
imurt_add_vm_test(NAME vm_usbserial SOURCES usbserial_test.cpp LIBS imurt::core LABELS usbserial TIMEOUT 900)
target_compile_definitions(vm_usbserial PRIVATE IMURT_VM_STREAM="$<TARGET_FILE:vm_serial_stream>")
add_dependencies(vm_usbserial vm_serial_stream)
