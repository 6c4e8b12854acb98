# The VM tier (labels usbserial, can): Debian's own kernel under qemu-system-x86_64 with a small initramfs, the host's
# root file system mounted read-only in the guest (tests/support/vm.hpp, docs/driver.md "The VM tier").
# The kernel is the newest /boot/vmlinuz-* whose modules are installed (linux-image-amd64). Nothing here is skipped
# when a piece is missing: the test fails and names the Debian package (tools/setup-deps.sh installs them).
file(GLOB imurt_vm_kernels /boot/vmlinuz-*)
set(IMURT_VM_KERNEL "")
set(IMURT_VM_KERNEL_RELEASE "")
foreach(k IN LISTS imurt_vm_kernels)
  string(REGEX REPLACE "^/boot/vmlinuz-" "" release "${k}")
  if(EXISTS /lib/modules/${release}/modules.dep AND (IMURT_VM_KERNEL_RELEASE STREQUAL ""
                                                     OR release VERSION_GREATER IMURT_VM_KERNEL_RELEASE))
    set(IMURT_VM_KERNEL "${k}")
    set(IMURT_VM_KERNEL_RELEASE "${release}")
  endif()
endforeach()
set(IMURT_VM_INITRAMFS ${CMAKE_CURRENT_BINARY_DIR}/initramfs-${IMURT_VM_KERNEL_RELEASE}.gz)
if(IMURT_VM_KERNEL)
  add_custom_command(OUTPUT ${IMURT_VM_INITRAMFS}
                     COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/make-initramfs.sh ${IMURT_VM_KERNEL_RELEASE} ${IMURT_VM_INITRAMFS}
                     DEPENDS make-initramfs.sh init
                     COMMENT "VM initramfs for ${IMURT_VM_KERNEL_RELEASE}")
  add_custom_target(vm_initramfs ALL DEPENDS ${IMURT_VM_INITRAMFS})
else()
  message(STATUS "VM tier: no /boot/vmlinuz-* with its modules (linux-image-amd64): the VM tests will fail")
  add_custom_target(vm_initramfs)
endif()

# imurt_add_vm_program(NAME n SOURCES ... [LIBS ...]): a host program that boots the VM (tests/support/vm.hpp), with
# the VM's kernel, initramfs and agent compiled in and the imurt CLI as IMURT_CLI. The figure programs are these.
function(imurt_add_vm_program)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;LIBS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE ${ARG_LIBS} Threads::Threads)
  target_include_directories(${ARG_NAME} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)
  target_compile_definitions(${ARG_NAME} PRIVATE IMURT_VM_KERNEL="${IMURT_VM_KERNEL}"
                                                 IMURT_VM_INITRAMFS="${IMURT_VM_INITRAMFS}"
                                                 IMURT_VM_AGENT="${CMAKE_CURRENT_FUNCTION_LIST_DIR}/guest-agent.sh"
                                                 IMURT_CLI="$<TARGET_FILE:imurt>")
  imurt_project_options(${ARG_NAME})
  add_dependencies(${ARG_NAME} imurt vm_initramfs)
endfunction()

# imurt_add_vm_test(NAME n SOURCES ... LIBS ... LABELS ...): such a program with GoogleTest, as one ctest test per
# binary (the VM boots once for all its cases).
function(imurt_add_vm_test)
  cmake_parse_arguments(ARG "" "NAME;TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  imurt_add_vm_program(NAME ${ARG_NAME} SOURCES ${ARG_SOURCES} LIBS ${ARG_LIBS} GTest::gtest)
  add_test(NAME ${ARG_NAME} COMMAND ${ARG_NAME} WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
  set_tests_properties(${ARG_NAME} PROPERTIES LABELS "${ARG_LABELS}" TIMEOUT ${ARG_TIMEOUT})
endfunction()

imurt_add_subfolders()
