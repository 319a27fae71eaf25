# sail_embed_text(OUT INPUT NAMESPACE NAME): a build rule writing a C++ source that defines
# `const char* NAMESPACE::NAME()` returning INPUT's text (through embed_text.cmake), so a
# program carries its data file and needs no install path; OUT receives the source's path
# for add_library.
set(SAIL_EMBED_TEXT_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/embed_text.cmake)
function(sail_embed_text out input namespace name)
  get_filename_component(base ${input} NAME)
  set(generated ${CMAKE_CURRENT_BINARY_DIR}/${name}.cpp)
  add_custom_command(OUTPUT ${generated}
    COMMAND ${CMAKE_COMMAND} -DINPUT=${input} -DOUTPUT=${generated} -DNAMESPACE=${namespace} -DNAME=${name}
            -P ${SAIL_EMBED_TEXT_SCRIPT}
    DEPENDS ${input} ${SAIL_EMBED_TEXT_SCRIPT}
    COMMENT "Embedding ${base}")
  set(${out} ${generated} PARENT_SCOPE)
endfunction()
