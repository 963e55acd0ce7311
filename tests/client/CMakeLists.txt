# grancyl-client tests: the client's pure parts (unit), the client
# binary without a server (unit) and against a real grancyld on a loopback port (integration,
# when that target exists).
find_package(PNG REQUIRED)

if(TARGET grancyl_client_core)
  add_executable(test_client_units test_client_units.cpp)
  # grancyl_engine: only for default_scene(), against which the client's own defaults are checked.
  target_link_libraries(test_client_units PRIVATE grancyl_client_core grancyl_engine PNG::PNG
                        GTest::gtest_main)
  gtest_discover_tests(test_client_units PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
  if(TARGET grancyl_formats)
    # `plot --file` reads time series the formats library writes.
    add_executable(test_client_plot_file test_client_plot_file.cpp)
    target_link_libraries(test_client_plot_file PRIVATE grancyl_client_core grancyl_formats
                          GTest::gtest_main)
    gtest_discover_tests(test_client_plot_file PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
  endif()

  add_executable(test_client_connection test_client_connection.cpp)
  target_link_libraries(test_client_connection PRIVATE grancyl_client_core GTest::gtest_main)
  gtest_discover_tests(test_client_connection PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

  add_library(grancyl_test_process STATIC process.cpp)
  target_include_directories(grancyl_test_process PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

  add_executable(test_client_cli test_client_cli.cpp)
  target_link_libraries(test_client_cli PRIVATE grancyl_test_process GTest::gtest_main)
  target_compile_definitions(test_client_cli PRIVATE
    GRANCYL_CLIENT_BIN="$<TARGET_FILE:grancyl-client>")
  add_dependencies(test_client_cli grancyl-client)
  if(TARGET grancyl_render)
    target_compile_definitions(test_client_cli PRIVATE GRANCYL_TEST_HAVE_RENDER)
  endif()

  # Layering: no engine code in the client binary (nm; fails on the engine's own programs).
  add_test(NAME client.links_no_engine_code
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/links_no_engine.sh $<TARGET_FILE:grancyl-client>)
  set_tests_properties(client.links_no_engine_code PROPERTIES LABELS unit SKIP_RETURN_CODE 77)
  gtest_discover_tests(test_client_cli PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)

  if(TARGET grancyld)
    add_executable(test_client_server test_client_server.cpp)
    target_link_libraries(test_client_server PRIVATE grancyl_test_process PNG::PNG
      GTest::gtest_main)
    target_compile_definitions(test_client_server PRIVATE
      GRANCYL_CLIENT_BIN="$<TARGET_FILE:grancyl-client>"
      GRANCYLD_BIN="$<TARGET_FILE:grancyld>")
    add_dependencies(test_client_server grancyl-client grancyld)
    gtest_discover_tests(test_client_server PROPERTIES LABELS integration DISCOVERY_TIMEOUT 60
      TIMEOUT 300)

    # --tls-ca / --tls-cert / --token and `health` against a real daemon with TLS and tokens.
    add_executable(test_client_security test_client_security.cpp)
    target_include_directories(test_client_security PRIVATE ${PROJECT_SOURCE_DIR}/tests/server)
    target_link_libraries(test_client_security PRIVATE grancyl_test_process GTest::gtest_main)
    target_compile_definitions(test_client_security PRIVATE
      GRANCYL_CLIENT_BIN="$<TARGET_FILE:grancyl-client>"
      GRANCYLD_BIN="$<TARGET_FILE:grancyld>")
    add_dependencies(test_client_security grancyl-client grancyld)
    gtest_discover_tests(test_client_security PROPERTIES LABELS integration
      DISCOVERY_TIMEOUT 60 TIMEOUT 300)
  endif()
endif()
