# Protobuf messages (C++ generated at build time) and the DDS envelope (C from idlc).
add_library(skysep_proto STATIC config.proto status.proto normstats.proto wire.proto
            tensorboard.proto)
add_library(skysep::proto ALIAS skysep_proto)
protobuf_generate(TARGET skysep_proto LANGUAGE cpp IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${PROJECT_BINARY_DIR}/proto)
target_include_directories(skysep_proto PUBLIC ${PROJECT_BINARY_DIR})
target_link_libraries(skysep_proto PUBLIC protobuf::libprotobuf)
# Generated code is not ours to warn about.
target_compile_options(skysep_proto PRIVATE -w)

idlc_generate(TARGET skysep_envelope_idl FILES envelope.idl)
# idlc_generate's INTERFACE target would compile envelope.c into every consumer: compile it once.
add_library(skysep_envelope STATIC)
add_library(skysep::envelope ALIAS skysep_envelope)
target_link_libraries(skysep_envelope PRIVATE skysep_envelope_idl PUBLIC CycloneDDS::ddsc)
target_include_directories(skysep_envelope PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
