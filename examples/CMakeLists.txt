add_executable(knee_flexion knee_flexion/main.cpp)
target_link_libraries(knee_flexion PRIVATE sinew::sinew sinew_warnings)

add_executable(custom_integrator custom_integrator/main.cpp)
target_link_libraries(custom_integrator PRIVATE sinew::sinew sinew_warnings)
