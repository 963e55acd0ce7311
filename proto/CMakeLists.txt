# grancyl_proto: C++ messages and gRPC stubs for grancyl.v1, grpc.health.v1 and
# grpc.reflection.v1.
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG QUIET)
if(gRPC_FOUND)
  set(GRANCYL_GRPCPP gRPC::grpc++)
else()
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(GRPCPP REQUIRED IMPORTED_TARGET grpc++)
  set(GRANCYL_GRPCPP PkgConfig::GRPCPP)
endif()
find_program(GRANCYL_GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)

set(_src ${CMAKE_CURRENT_SOURCE_DIR})
set(_gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${_gen})

set(GRANCYL_PROTO_FILES grancyl/v1/grancyl.proto grpc/health/v1/health.proto)
# gRPC serves reflection v1 itself from 1.60 on; before that (Debian 12 has 1.51) grancyld
# serves it (server/reflection_v1.*). Never both: the two copies of grpc.reflection.v1 would
# clash in protobuf's descriptor pool at start-up.
if(gRPC_FOUND)
  set(_grpc_version ${gRPC_VERSION})
else()
  set(_grpc_version ${GRPCPP_VERSION})
endif()
if(_grpc_version VERSION_LESS 1.60)
  set(GRANCYL_OWN_REFLECTION_V1 ON CACHE INTERNAL "grancyld serves grpc.reflection.v1 itself")
  list(APPEND GRANCYL_PROTO_FILES grpc/reflection/v1/reflection.proto)
  message(STATUS "gRPC ${_grpc_version}: grancyld serves reflection v1 itself")
else()
  set(GRANCYL_OWN_REFLECTION_V1 OFF CACHE INTERNAL "gRPC serves grpc.reflection.v1")
  message(STATUS "gRPC ${_grpc_version}: reflection v1 served by gRPC's plugin")
endif()
set(_generated)
foreach(p ${GRANCYL_PROTO_FILES})
  string(REGEX REPLACE "\\.proto$" "" stem ${p})
  set(_out ${_gen}/${stem}.pb.cc ${_gen}/${stem}.pb.h
           ${_gen}/${stem}.grpc.pb.cc ${_gen}/${stem}.grpc.pb.h)
  add_custom_command(
    OUTPUT ${_out}
    COMMAND protobuf::protoc
      --proto_path=${_src}
      --cpp_out=${_gen}
      --grpc_out=${_gen}
      --plugin=protoc-gen-grpc=${GRANCYL_GRPC_CPP_PLUGIN}
      ${_src}/${p}
    DEPENDS ${_src}/${p} protobuf::protoc
    COMMENT "protoc ${p}"
    VERBATIM)
  list(APPEND _generated ${_out})
endforeach()

add_library(grancyl_proto STATIC ${_generated})
add_library(grancyl::proto ALIAS grancyl_proto)
target_include_directories(grancyl_proto SYSTEM PUBLIC $<BUILD_INTERFACE:${_gen}>)
target_link_libraries(grancyl_proto PUBLIC protobuf::libprotobuf ${GRANCYL_GRPCPP})
if(GRANCYL_OWN_REFLECTION_V1)
  target_compile_definitions(grancyl_proto PUBLIC GRANCYL_OWN_REFLECTION_V1=1)
endif()
# Generated code is not ours to fix.
target_compile_options(grancyl_proto PRIVATE -w)

install(FILES ${_src}/grancyl/v1/grancyl.proto DESTINATION ${CMAKE_INSTALL_DATADIR}/grancyl/proto/grancyl/v1)
