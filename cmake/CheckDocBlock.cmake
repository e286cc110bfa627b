# cmake -DCOMMAND=<exe;args> -DDOC=<file.md> -DNAME=<block> -P CheckDocBlock.cmake
# Fails when the block between "<!-- BEGIN NAME -->" and "<!-- END NAME -->" in DOC differs
# from what COMMAND prints, so generated documentation cannot drift from the code.
execute_process(COMMAND ${COMMAND} OUTPUT_VARIABLE generated RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${COMMAND} failed with ${rc}")
endif()
file(READ "${DOC}" text)
string(FIND "${text}" "<!-- BEGIN ${NAME} -->\n" begin)
string(FIND "${text}" "<!-- END ${NAME} -->" end)
if(begin EQUAL -1 OR end EQUAL -1)
  message(FATAL_ERROR "${DOC}: no '<!-- BEGIN ${NAME} -->' ... '<!-- END ${NAME} -->' block")
endif()
string(LENGTH "<!-- BEGIN ${NAME} -->\n" marker)
math(EXPR start "${begin} + ${marker}")
math(EXPR length "${end} - ${start}")
string(SUBSTRING "${text}" ${start} ${length} documented)
if(NOT documented STREQUAL generated)
  file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/${NAME}.generated.md" "${generated}")
  message(FATAL_ERROR "${DOC} is out of date: regenerate the '${NAME}' block with `${COMMAND}` "
                      "(generated text written to ${CMAKE_CURRENT_BINARY_DIR}/${NAME}.generated.md)")
endif()
message(STATUS "${DOC}: '${NAME}' block matches the code")
