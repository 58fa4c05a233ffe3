# libFuzzer targets; configure with clang and -DCPDIP_FUZZ=ON (scripts/test.sh does).
add_executable(rig_file_fuzz rig_file_fuzz.cpp)
target_compile_options(rig_file_fuzz PRIVATE -fsanitize=fuzzer)
target_link_options(rig_file_fuzz PRIVATE -fsanitize=fuzzer)
target_link_libraries(rig_file_fuzz PRIVATE cpdip::cpdip cpdip_warnings)
add_executable(scenario_file_fuzz scenario_file_fuzz.cpp)
target_compile_options(scenario_file_fuzz PRIVATE -fsanitize=fuzzer)
target_link_options(scenario_file_fuzz PRIVATE -fsanitize=fuzzer)
target_link_libraries(scenario_file_fuzz PRIVATE cpdip::cpdip cpdip_warnings)
