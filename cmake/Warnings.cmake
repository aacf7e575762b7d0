# Project-wide compile flags: one place for warnings and sanitizers.
add_library(rotahrs_flags INTERFACE)
target_compile_options(rotahrs_flags INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -Wcast-align -Wnull-dereference -Wdouble-promotion -Wformat=2 -Wimplicit-fallthrough
  # C++ only: the C examples link the same libraries.
  $<$<COMPILE_LANGUAGE:CXX>:-Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual>)
if(ROTAHRS_WERROR)
  target_compile_options(rotahrs_flags INTERFACE -Werror)
endif()
if(ROTAHRS_SANITIZE)
  target_compile_options(rotahrs_flags INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(rotahrs_flags INTERFACE -fsanitize=address,undefined)
endif()
# Library headers are included as "folder/header.hpp" from the repository root.
target_include_directories(rotahrs_flags INTERFACE ${PROJECT_SOURCE_DIR})
