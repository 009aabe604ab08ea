# Run at build time (cmake -P): writes git_describe.cc with the commit the
# binary is built from. DESCRIBE, when given (the image build has no .git),
# wins over `git describe`. configure_file rewrites the file only when the
# text changed, so an unchanged commit recompiles nothing.
#   -DSOURCE_DIR=... -DINPUT=git_describe.cc.in -DOUTPUT=... [-DDESCRIBE=...]
set(CROWDRL_GIT_DESCRIBE "${DESCRIBE}")
if(NOT CROWDRL_GIT_DESCRIBE)
  execute_process(COMMAND git describe --always --dirty
                  WORKING_DIRECTORY "${SOURCE_DIR}"
                  OUTPUT_VARIABLE CROWDRL_GIT_DESCRIBE
                  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0 OR NOT CROWDRL_GIT_DESCRIBE)
    set(CROWDRL_GIT_DESCRIBE unknown)
  endif()
endif()
configure_file("${INPUT}" "${OUTPUT}" @ONLY)
