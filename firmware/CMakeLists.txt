# The firmware (issue 28, docs/firmware.md): the protocol's tests on the host,
# and the Cortex-M4F test image under qemu when Debian's gcc-arm-none-eabi,
# libnewlib-arm-none-eabi and qemu-system-arm are there. The library itself
# compiles protocol.c, plant.c and the host port into cpdip (src/CMakeLists.txt).

set(fw ${CMAKE_CURRENT_SOURCE_DIR})
set(fw_c99 -Wall -Wextra -Wpedantic -Werror)

# the protocol's tests and the period over the stub hardware layer, on the host
add_executable(cpdip_firmware_host_tests tests/host_main.c tests/protocol_tests.c tests/check.c
                                         tests/framing_tests.c src/protocol.c src/plant.c
                                         src/serve.c src/framing.c
                                         ports/cortex-m/board.c)
set_target_properties(cpdip_firmware_host_tests PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                      C_EXTENSIONS OFF)
target_include_directories(cpdip_firmware_host_tests PRIVATE include tests ports/cortex-m)
target_compile_options(cpdip_firmware_host_tests PRIVATE ${fw_c99})
add_test(NAME firmware.protocol.host COMMAND cpdip_firmware_host_tests)

# the serial framing against docs/protocol.md's rules written out in Python
# (tests/test_framing.py): the page's worked example, random datagrams built
# by struct, damaged lines
add_executable(cpdip_firmware_frame_tool tests/frame_tool.c src/framing.c)
set_target_properties(cpdip_firmware_frame_tool PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                      C_EXTENSIONS OFF)
target_include_directories(cpdip_firmware_frame_tool PRIVATE include)
target_compile_options(cpdip_firmware_frame_tool PRIVATE ${fw_c99})
find_package(Python3 COMPONENTS Interpreter)
if(Python3_Interpreter_FOUND)
  add_test(NAME firmware.framing.python
           COMMAND ${Python3_EXECUTABLE} ${fw}/tests/test_framing.py
                   $<TARGET_FILE:cpdip_firmware_frame_tool> ${PROJECT_SOURCE_DIR}/docs/protocol.md)
endif()

find_program(CPDIP_ARM_GCC arm-none-eabi-gcc)
find_program(CPDIP_ARM_SIZE arm-none-eabi-size)
find_program(CPDIP_QEMU_ARM qemu-system-arm)
if(NOT (CPDIP_ARM_GCC AND CPDIP_ARM_SIZE AND CPDIP_QEMU_ARM AND TARGET cpdip_codegen_vectors))
  message(WARNING "the Cortex-M4F test image is left out: it needs arm-none-eabi-gcc, "
          "libnewlib-arm-none-eabi and qemu-system-arm (scripts/deps.sh installs them)")
  add_test(NAME firmware.cortex_m4f.qemu
           COMMAND ${CMAKE_COMMAND} -E echo "skipped: no arm-none-eabi-gcc or qemu-system-arm")
  set_tests_properties(firmware.cortex_m4f.qemu PROPERTIES SKIP_REGULAR_EXPRESSION "skipped:")
  return()
endif()

# Cortex-M4F with its single-precision FPU, hard-float calling convention;
# -std=c99 (no fused multiply-adds: GCC's default in ISO mode), as a board's
# build would compile the generated controller
set(arm_flags -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -std=c99 ${fw_c99} -O2
              -ffunction-sections -fdata-sections)
set(arm_dir ${CMAKE_CURRENT_BINARY_DIR}/cortex-m)
file(MAKE_DIRECTORY ${arm_dir})
add_custom_command(OUTPUT ${arm_dir}/vectors.c
                   COMMAND cpdip_codegen_vectors ${arm_dir}/vectors.c
                   DEPENDS cpdip_codegen_vectors
                   COMMENT "the generated controllers' vectors for the Cortex-M4F")
set(arm_sources ${fw}/src/protocol.c ${fw}/src/plant.c ${fw}/src/serve.c ${fw}/src/framing.c
                ${fw}/tests/protocol_tests.c ${fw}/tests/framing_tests.c ${fw}/tests/check.c ${fw}/ports/cortex-m/board.c
                ${fw}/ports/cortex-m/startup.c ${fw}/ports/cortex-m/main.c ${arm_dir}/vectors.c
                ${CPDIP_CODEGEN_FLOAT_SOURCES})
# cpdip_arm_objects(OUT DIR SOURCES INCLUDES DEPENDS): each source compiled
# by arm-none-eabi-gcc with arm_flags into DIR/NAME.o, the objects' paths
# into OUT; each depends on its source and on DEPENDS (the headers)
function(cpdip_arm_objects out dir sources includes depends)
  set(objects)
  set(include_flags)
  foreach(inc IN LISTS includes)
    list(APPEND include_flags -I${inc})
  endforeach()
  foreach(src IN LISTS sources)
    get_filename_component(name ${src} NAME_WE)
    set(obj ${dir}/${name}.o)
    add_custom_command(
      OUTPUT ${obj}
      COMMAND ${CPDIP_ARM_GCC} ${arm_flags} ${include_flags} -c ${src} -o ${obj}
      DEPENDS ${src} ${depends}
      COMMENT "arm-none-eabi-gcc ${name}.c"
      VERBATIM)
    list(APPEND objects ${obj})
  endforeach()
  set(${out} ${objects} PARENT_SCOPE)
endfunction()
set(fw_headers ${fw}/include/cpdip_fw/protocol.h ${fw}/include/cpdip_fw/plant.h
               ${fw}/include/cpdip_fw/hal.h ${fw}/include/cpdip_fw/error.h
               ${fw}/include/cpdip_fw/framing.h ${fw}/include/cpdip_fw/pil.h ${fw}/src/bytes.h
               ${fw}/ports/cortex-m/systick.h ${fw}/ports/cortex-m/uart.h)
cpdip_arm_objects(arm_objects ${arm_dir} "${arm_sources}"
                  "${fw}/include;${fw}/tests;${fw}/ports/cortex-m;${CPDIP_CODEGEN_GEN_DIR}"
                  "${fw_headers};${fw}/tests/check.h;${fw}/tests/framing_tests.h;${fw}/ports/cortex-m/vectors.h")
add_custom_command(
  OUTPUT ${arm_dir}/cpdip_firmware_tests.elf
  COMMAND ${CPDIP_ARM_GCC} -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
          -T ${fw}/ports/cortex-m/mps2_an386.ld -nostartfiles --specs=rdimon.specs
          -Wl,--gc-sections -Wl,-Map=${arm_dir}/cpdip_firmware_tests.map ${arm_objects}
          -o ${arm_dir}/cpdip_firmware_tests.elf
  DEPENDS ${arm_objects} ${fw}/ports/cortex-m/mps2_an386.ld
  COMMENT "the Cortex-M4F test image"
  VERBATIM)
add_custom_target(cpdip_firmware_cortex_m ALL DEPENDS ${arm_dir}/cpdip_firmware_tests.elf)

# the image under qemu: semihosting for its output, -icount so that the
# SysTick counts instructions (its per-period count is then repeatable)
add_test(NAME firmware.cortex_m4f.qemu
         COMMAND ${CPDIP_QEMU_ARM} -M mps2-an386 -cpu cortex-m4 -nographic -monitor none
                 -serial none -semihosting-config enable=on,target=native -icount shift=0
                 -kernel ${arm_dir}/cpdip_firmware_tests.elf)
set_tests_properties(firmware.cortex_m4f.qemu PROPERTIES PASS_REGULAR_EXPRESSION "ALL PASSED"
                     FAIL_REGULAR_EXPRESSION "FAILED" TIMEOUT 600)
# the generated controller's own size on the target, and the image's
add_test(NAME firmware.cortex_m4f.size
         COMMAND ${CPDIP_ARM_SIZE} ${arm_dir}/cc_f_fig6.o ${arm_dir}/cc_f_swingup.o
                 ${arm_dir}/protocol.o ${arm_dir}/plant.o ${arm_dir}/serve.o
                 ${arm_dir}/cpdip_firmware_tests.elf)

# Processor in the loop over the UART (docs/codegen.md): the fig6 float
# controller, generated under the PIL image's name (cpdip_ctl), in the image
# that answers the host's steps over UART0 (ports/cortex-m/pil_main.c), and
# the same generated C built for this host as a shared library. The test
# (tests/test_pil_uart.py) speaks the PIL messages from Python's own COBS,
# struct and zlib: every period's command from the emulated target bit for
# bit the host build's, a damaged frame dropped. The sanitizer build leaves
# it out: none of its code runs sanitized.
if(NOT CPDIP_SANITIZE AND Python3_Interpreter_FOUND)
  set(pil_dir ${CMAKE_CURRENT_BINARY_DIR}/pil)
  file(MAKE_DIRECTORY ${pil_dir})
  add_custom_command(
    OUTPUT ${pil_dir}/cpdip_ctl.c ${pil_dir}/cpdip_ctl.h
    COMMAND $<TARGET_FILE:cpdip_cli> codegen controller --preset fig6 --precision float
            --name cpdip_ctl --out ${pil_dir}
    DEPENDS cpdip_cli
    COMMENT "cpdip codegen controller --preset fig6 --precision float --name cpdip_ctl"
    VERBATIM)
  set(pil_sources ${fw}/src/protocol.c ${fw}/src/framing.c ${fw}/src/pil.c
                  ${fw}/ports/cortex-m/uart.c ${fw}/ports/cortex-m/startup.c
                  ${fw}/ports/cortex-m/pil_main.c ${pil_dir}/cpdip_ctl.c)
  cpdip_arm_objects(pil_objects ${pil_dir} "${pil_sources}"
                    "${fw}/include;${fw}/ports/cortex-m;${pil_dir}"
                    "${fw_headers};${pil_dir}/cpdip_ctl.h")
  add_custom_command(
    OUTPUT ${pil_dir}/cpdip_pil_fig6.elf
    COMMAND ${CPDIP_ARM_GCC} -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16
            -T ${fw}/ports/cortex-m/mps2_an386.ld -nostartfiles --specs=rdimon.specs
            -Wl,--gc-sections ${pil_objects} -lm -o ${pil_dir}/cpdip_pil_fig6.elf
    DEPENDS ${pil_objects} ${fw}/ports/cortex-m/mps2_an386.ld
    COMMENT "the PIL image (fig6, float)"
    VERBATIM)
  add_custom_target(cpdip_firmware_pil ALL DEPENDS ${pil_dir}/cpdip_pil_fig6.elf)
  add_library(cpdip_pil_host_fig6 SHARED ${pil_dir}/cpdip_ctl.c)
  set_target_properties(cpdip_pil_host_fig6 PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                        C_EXTENSIONS OFF)
  target_compile_options(cpdip_pil_host_fig6 PRIVATE ${fw_c99})
  target_link_libraries(cpdip_pil_host_fig6 PRIVATE m)
  add_test(NAME firmware.pil.uart
           COMMAND ${Python3_EXECUTABLE} ${fw}/tests/test_pil_uart.py ${CPDIP_QEMU_ARM}
                   ${pil_dir}/cpdip_pil_fig6.elf $<TARGET_FILE:cpdip_pil_host_fig6>)
  set_tests_properties(firmware.pil.uart PROPERTIES TIMEOUT 300)
endif()
