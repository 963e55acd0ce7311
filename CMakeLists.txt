cmake_minimum_required(VERSION 3.25)
project(grancyl VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Granular segregation in a rotating cylinder (Rapaport 2007 model)")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(GRANCYL_BUILD_TESTS "Build the test suite" ON)
option(GRANCYL_BUILD_SERVER "Build grancyld, grancyl-client and the gRPC API" ON)
option(GRANCYL_BUILD_BENCH "Build the benchmarks" ON)
option(GRANCYL_NATIVE "Tune for the build machine (-march=native)" OFF)

include(GNUInstallDirs)
include(CTest)

add_compile_options(-Wall -Wextra)
if(GRANCYL_NATIVE)
  add_compile_options(-march=native)
endif()
# Without -ffp-contract=off GCC fuses a*b+c into FMAs wherever the target has them (the
# kernels forbid it themselves): a native or non-x86 build's trajectory would part bitwise
# from the portable x86-64 build's, and a checkpoint moved between them continue differently.
# Portable x86-64 code has no FMA, so it is left as it was.
if(GRANCYL_NATIVE OR NOT CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  add_compile_options(-ffp-contract=off)
endif()

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Threads REQUIRED)

add_subdirectory(engine)
add_subdirectory(plot)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render/CMakeLists.txt)
  add_subdirectory(render)
endif()
add_subdirectory(apps)
foreach(dir proto server client)
  if(GRANCYL_BUILD_SERVER AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
if(GRANCYL_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
if(BUILD_TESTING AND GRANCYL_BUILD_TESTS)
  add_subdirectory(tests)
endif()

# Package config so other CMake projects can find_package(grancyl).
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/grancylConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/grancylConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/grancyl)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/grancylConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)  # 0.x: a minor release may break the API
install(EXPORT grancylTargets NAMESPACE grancyl::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/grancyl)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/grancylConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/grancylConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/grancyl)
