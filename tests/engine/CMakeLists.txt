# Engine unit and physics tests (lead). Helpers append self-contained blocks below.
foreach(t test_contact_law test_observables test_simulation)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${t}.cpp)
    add_executable(${t} ${t}.cpp)
    target_link_libraries(${t} PRIVATE grancyl_engine GTest::gtest_main)
    target_include_directories(${t} PRIVATE ${PROJECT_SOURCE_DIR}/engine/src)
    gtest_discover_tests(${t} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
  endif()
endforeach()
