# spirl_proto: generated C++ for every schema in this folder.
file(GLOB SPIRL_PROTO_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.proto)
add_library(spirl_proto STATIC ${SPIRL_PROTO_FILES})
target_link_libraries(spirl_proto PUBLIC protobuf::libprotobuf)
target_include_directories(spirl_proto PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/..)
protobuf_generate(TARGET spirl_proto LANGUAGE cpp
  IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}/..
  PROTOC_OUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/..)
# Generated code trips some of our warnings; it is not ours to fix.
target_compile_options(spirl_proto PRIVATE -w)
