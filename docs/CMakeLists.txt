# The example plugin of ABI.md, built so the documentation cannot rot, with the flags of
# every shipped plugin. It is not shipped: load it with --plugin-dir <build>/docs/example_plugin.
sb_add_plugin(hello_curve SOURCES example_plugin/hello_curve.cpp OUTPUT_DIR ${CMAKE_CURRENT_BINARY_DIR}/example_plugin)
