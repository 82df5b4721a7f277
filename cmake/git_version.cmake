# Run at build time (solver/CMakeLists.txt, target lpbf_version): the solver identity that
# summaries and campaign attempts record is the checkout being built, not the one CMake was
# configured at. configure_file rewrites the header only when the text changes, so a build
# without a new commit recompiles nothing.
execute_process(COMMAND git describe --always --dirty --tags
                WORKING_DIRECTORY ${SOURCE_DIR}
                OUTPUT_VARIABLE LPBF_GIT_DESCRIBE OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT LPBF_GIT_DESCRIBE)
  set(LPBF_GIT_DESCRIBE "unknown")
endif()
configure_file(${INPUT} ${OUTPUT} @ONLY)
