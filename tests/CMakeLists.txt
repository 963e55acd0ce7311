find_package(GTest REQUIRED)
include(GoogleTest)
foreach(d engine io plot render server client install)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()

# The grancyl program itself.
if(TARGET grancyl)
  add_test(NAME app.run_keeps_the_users_scene_file
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/apps/run_keeps_own_scene.sh $<TARGET_FILE:grancyl>)
  set_tests_properties(app.run_keeps_the_users_scene_file PROPERTIES LABELS unit TIMEOUT 120)
  add_test(NAME app.validate_counts_file_starts
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/apps/validate_counts_file_starts.sh $<TARGET_FILE:grancyl>)
  set_tests_properties(app.validate_counts_file_starts PROPERTIES LABELS unit TIMEOUT 120)
  add_test(NAME app.fresh_run_replaces_old_outputs
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/apps/fresh_run_replaces_outputs.sh $<TARGET_FILE:grancyl>)
  set_tests_properties(app.fresh_run_replaces_old_outputs PROPERTIES LABELS unit TIMEOUT 120)
  add_test(NAME app.stop_signals_pause_the_run
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/apps/stop_signals_pause_the_run.sh $<TARGET_FILE:grancyl>)
  set_tests_properties(app.stop_signals_pause_the_run PROPERTIES LABELS unit TIMEOUT 180)
  add_test(NAME app.run_writes_an_event_log
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/apps/run_writes_an_event_log.sh $<TARGET_FILE:grancyl>)
  set_tests_properties(app.run_writes_an_event_log PROPERTIES LABELS unit TIMEOUT 120)
endif()

# Style: every C/C++ file as the root .clang-format lays it out. Only with clang-format 14
# (Debian 12's), the version the tree is formatted with: others lay out a few constructs
# differently.
find_program(GRANCYL_CLANG_FORMAT NAMES clang-format-14 clang-format)
if(GRANCYL_CLANG_FORMAT)
  execute_process(COMMAND ${GRANCYL_CLANG_FORMAT} --version OUTPUT_VARIABLE cf_version)
  if(cf_version MATCHES "version 14\\.")
    add_test(NAME style.clang_format
             COMMAND ${CMAKE_COMMAND} -DCLANG_FORMAT=${GRANCYL_CLANG_FORMAT}
                     -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -P
                     ${CMAKE_CURRENT_SOURCE_DIR}/style/check_format.cmake)
    set_tests_properties(style.clang_format PROPERTIES LABELS unit)
  else()
    message(STATUS "style.clang_format: skipped (clang-format 14 wanted, found ${cf_version})")
  endif()
endif()
