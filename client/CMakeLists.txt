# grancyl-client: command-line client for grancyld, and the PNG plotting library it uses.
add_subdirectory(plot)
