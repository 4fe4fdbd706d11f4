# The hardware abstraction layer, one folder per part of hal/.
add_subdirectory(can)
add_subdirectory(mit)
add_subdirectory(canopen)
add_subdirectory(mock)
add_subdirectory(backends)
add_subdirectory(nao)
