file(GLOB MACROCAL_APP_SOURCES CONFIGURE_DEPENDS macrocal/*.cc)
add_executable(macrocal ${MACROCAL_APP_SOURCES})
target_compile_options(macrocal PRIVATE ${MACROCAL_WARNINGS})
target_link_libraries(macrocal PRIVATE macrocal::plugins CLI11::CLI11)
