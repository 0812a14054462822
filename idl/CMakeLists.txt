# idl: the DDS topic types (ehlc.idl), compiled by Cyclone DDS's idlc into C types with their
# type information, in a library of their own: the generated C is not held to the project's
# C++ warnings. The generated header is ehlc.h in this directory's build tree.
find_package(CycloneDDS 0.10 REQUIRED)
idlc_generate(TARGET ehlc_idl_generated FILES ${CMAKE_CURRENT_SOURCE_DIR}/ehlc.idl)
add_library(ehlc_idl STATIC)
add_library(ehlc::idl ALIAS ehlc_idl)
# Privately, so the generated sources are compiled here once, not into every consumer.
target_link_libraries(ehlc_idl PRIVATE ehlc_idl_generated PUBLIC CycloneDDS::ddsc)
target_include_directories(ehlc_idl SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
set_target_properties(ehlc_idl PROPERTIES LINKER_LANGUAGE C)
# The project-wide rule for every translation unit (tests/lint/check_flags.py), though the
# generated code only describes the types.
target_compile_options(ehlc_idl PRIVATE -ffp-contract=off)
