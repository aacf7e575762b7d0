rotahrs_test(test_cli SOURCES test_cli.cpp LIBS rotahrs_storage rotahrs_snapshot nlohmann_json::nlohmann_json LABELS cli)
target_compile_definitions(test_cli PRIVATE ROTAHRS_CLI="$<TARGET_FILE:rotahrs>")
add_dependencies(test_cli rotahrs)
