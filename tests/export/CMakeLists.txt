# Exported policies in ONNX Runtime (npm onnxruntime-node in deploy/.node/; skips without it).
add_test(NAME onnx_export_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/onnx_export_test.sh $<TARGET_FILE:skysep>
          ${PROJECT_SOURCE_DIR})
set_tests_properties(onnx_export_test PROPERTIES LABELS "integration" TIMEOUT 300
                     SKIP_RETURN_CODE 77)
