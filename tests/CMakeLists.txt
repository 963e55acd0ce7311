find_package(GTest REQUIRED)
include(GoogleTest)
foreach(d engine io plot render server client install)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
    add_subdirectory(${d})
  endif()
endforeach()

# The grancyl program itself: shell tests, each given the program's path (NAME SCRIPT).
if(TARGET grancyl)
  foreach(app_test
          run_keeps_the_users_scene_file:run_keeps_own_scene
          validate_counts_file_starts:validate_counts_file_starts
          fresh_run_replaces_old_outputs:fresh_run_replaces_outputs
          stop_signals_pause_the_run:stop_signals_pause_the_run
          run_writes_an_event_log:run_writes_an_event_log
          run_warns_of_a_full_disk:run_warns_of_a_full_disk
          usage_errors_name_the_option:usage_errors_name_the_option)
    string(REPLACE ":" ";" parts ${app_test})
    list(GET parts 0 name)
    list(GET parts 1 script)
    # Second argument, where the server's tests are built: their write-failing shim.
    add_test(NAME app.${name}
             COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/apps/${script}.sh $<TARGET_FILE:grancyl>
                     $<$<TARGET_EXISTS:grancyl_test_fail_writes>:$<TARGET_FILE:grancyl_test_fail_writes>>)
    set_tests_properties(app.${name} PROPERTIES LABELS unit TIMEOUT 180)
  endforeach()
endif()

# --help: every program built here and every script directly in bench/ deploy/ fuzz/
# scripts/ validation/ (found by the test itself).
set(_help_programs)
foreach(program grancyl grancyld grancyl-client grancyl-render bench_drum bench_accuracy
        bench_stability bench_render)
  list(APPEND _help_programs $<$<TARGET_EXISTS:${program}>:$<TARGET_FILE:${program}>>)
endforeach()
add_test(NAME everything_takes_help
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/everything_takes_help.sh ${PROJECT_SOURCE_DIR}
                 ${_help_programs}
         COMMAND_EXPAND_LISTS)  # a program not built adds no (empty) argument
set_tests_properties(everything_takes_help PROPERTIES LABELS unit TIMEOUT 300)

# docs/validation.md's standing (each run's row from the report that simulated it furthest)
# must be the one the reports beside it give: a report regenerated without --refresh-notes
# would leave the main report showing older verdicts. Reads markdown only (no h5py).
add_test(NAME validation.standing_is_current
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/validation/standing.py --check
                 --report ${PROJECT_SOURCE_DIR}/docs/validation.md)
set_tests_properties(validation.standing_is_current PROPERTIES LABELS unit TIMEOUT 60)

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
