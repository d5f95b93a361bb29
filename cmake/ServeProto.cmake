# trajcat_serve_proto: the C++ messages and gRPC stubs generated from proto/trajcat/serve/v1/
# (protoc + grpc_cpp_plugin at build time), and the Python modules for the Python client
# (python/trajcat_serve/, grpc_python_plugin) next to them in the build tree.
set(serve_proto_dir ${PROJECT_SOURCE_DIR}/proto)
set(serve_proto ${serve_proto_dir}/trajcat/serve/v1/policy.proto)
set(serve_gen ${PROJECT_BINARY_DIR}/proto)
set(serve_cpp ${serve_gen}/trajcat/serve/v1/policy.pb.cc ${serve_gen}/trajcat/serve/v1/policy.pb.h
              ${serve_gen}/trajcat/serve/v1/policy.grpc.pb.cc
              ${serve_gen}/trajcat/serve/v1/policy.grpc.pb.h)
get_target_property(grpc_cpp_plugin gRPC::grpc_cpp_plugin LOCATION)
add_custom_command(
  OUTPUT ${serve_cpp}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${serve_gen}
  COMMAND ${Protobuf_PROTOC_EXECUTABLE} -I ${serve_proto_dir} --cpp_out=${serve_gen}
          --grpc_out=${serve_gen} --plugin=protoc-gen-grpc=${grpc_cpp_plugin} ${serve_proto}
  DEPENDS ${serve_proto}
  COMMENT "protoc: trajcat/serve/v1/policy.proto (C++)")
add_library(trajcat_serve_proto STATIC ${serve_cpp})
target_include_directories(trajcat_serve_proto PUBLIC ${serve_gen})
target_link_libraries(trajcat_serve_proto PUBLIC gRPC::grpc++ protobuf::libprotobuf)
set_target_properties(trajcat_serve_proto PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Python stubs: build/python/trajcat_serve/v1/policy_pb2.py and policy_pb2_grpc.py.
find_program(TRAJCAT_GRPC_PYTHON_PLUGIN grpc_python_plugin)
if(TRAJCAT_GRPC_PYTHON_PLUGIN)
  set(py_gen ${PROJECT_BINARY_DIR}/python)
  set(py_out ${py_gen}/trajcat/serve/v1/policy_pb2.py ${py_gen}/trajcat/serve/v1/policy_pb2_grpc.py)
  add_custom_command(
    OUTPUT ${py_out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${py_gen}
    COMMAND ${Protobuf_PROTOC_EXECUTABLE} -I ${serve_proto_dir} --python_out=${py_gen}
            --grpc_out=${py_gen} --plugin=protoc-gen-grpc=${TRAJCAT_GRPC_PYTHON_PLUGIN}
            ${serve_proto}
    DEPENDS ${serve_proto}
    COMMENT "protoc: trajcat/serve/v1/policy.proto (Python)")
  add_custom_target(trajcat_serve_python ALL DEPENDS ${py_out})
endif()

