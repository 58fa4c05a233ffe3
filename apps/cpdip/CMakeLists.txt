add_executable(cpdip_cli
  main.cpp
  cli_util.cpp
  cmd_model.cpp
  cmd_reproduce.cpp
  cmd_circuit.cpp
  circuit_report.cpp
  cmd_lqr.cpp
  lqr_report.cpp
  cmd_simulate.cpp
  simulate_report.cpp
  cmd_identify.cpp
  identify_report.cpp
)
set_target_properties(cpdip_cli PROPERTIES OUTPUT_NAME cpdip)
target_link_libraries(cpdip_cli PRIVATE cpdip::cpdip CLI11::CLI11 fmt::fmt nlohmann_json::nlohmann_json
                      cpdip_warnings)
install(TARGETS cpdip_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
