# grancyl: the single-machine runner (run / validate / analyze).
if(TARGET grancyl_run)
  find_package(CLI11 CONFIG REQUIRED)
  add_executable(grancyl grancyl.cpp run_log.cpp stop_signals.cpp)
  target_link_libraries(grancyl PRIVATE grancyl_run CLI11::CLI11)
  install(TARGETS grancyl RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
