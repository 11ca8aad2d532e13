# Writes generated/revision.hpp with `git describe` of the source tree, run
# at every build (not only at configure time), so that the revision in every
# output file is that of the code built. configure_file leaves the file
# untouched when the revision has not changed: nothing recompiles then.
#   cmake -DSOURCE_DIR=... -DOUTPUT=... -P src/revision.cmake
execute_process(COMMAND git describe --always --dirty --abbrev=12
                WORKING_DIRECTORY ${SOURCE_DIR}
                OUTPUT_VARIABLE JAMDEM_REVISION OUTPUT_STRIP_TRAILING_WHITESPACE
                ERROR_QUIET)
if(NOT JAMDEM_REVISION)
  set(JAMDEM_REVISION "unknown")
endif()
configure_file(${SOURCE_DIR}/src/revision.hpp.in ${OUTPUT} @ONLY)
