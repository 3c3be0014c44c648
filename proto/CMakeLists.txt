# spirl_proto: generated C++ for every schema in this folder. Schemas import each other as
# "proto/<name>.proto" and C++ includes them as "proto/<name>.pb.h".
file(GLOB SPIRL_PROTO_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.proto)
set(SPIRL_PROTO_SOURCES)
foreach(proto_file ${SPIRL_PROTO_FILES})
  get_filename_component(proto_name ${proto_file} NAME_WE)
  set(generated_cc ${PROJECT_BINARY_DIR}/proto/${proto_name}.pb.cc)
  set(generated_h ${PROJECT_BINARY_DIR}/proto/${proto_name}.pb.h)
  add_custom_command(
    OUTPUT ${generated_cc} ${generated_h}
    COMMAND protobuf::protoc --cpp_out=${PROJECT_BINARY_DIR} -I ${PROJECT_SOURCE_DIR} ${proto_file}
    DEPENDS ${proto_file} protobuf::protoc
    COMMENT "protoc ${proto_name}.proto"
    VERBATIM)
  list(APPEND SPIRL_PROTO_SOURCES ${generated_cc})
endforeach()
add_library(spirl_proto STATIC ${SPIRL_PROTO_SOURCES})
target_link_libraries(spirl_proto PUBLIC protobuf::libprotobuf)
# protoc's files each define the same file-local tables: they cannot share a unity batch.
set_target_properties(spirl_proto PROPERTIES UNITY_BUILD OFF)
target_include_directories(spirl_proto PUBLIC ${PROJECT_BINARY_DIR})
# Generated code trips some of our warnings; it is not ours to fix.
target_compile_options(spirl_proto PRIVATE -w)
