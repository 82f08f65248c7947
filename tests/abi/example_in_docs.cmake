# docs/ABI.md shows the example plugin in full: its copy must be the file the build
# compiles, letter for letter. cmake -DDOC=<ABI.md> -DSRC=<hello_curve.cpp> -P this
file(READ "${DOC}" doc)
file(READ "${SRC}" src)
string(FIND "${doc}" "```cpp\n${src}```" at)
if(at EQUAL -1)
  message(FATAL_ERROR "${DOC} does not show ${SRC} as it is: copy the file into its ```cpp block")
endif()
