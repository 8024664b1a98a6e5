# 0D bubble scenes (kind = "bubble", issue 3): the cases through the registry and the output
# folder, against closed forms and CVODE; bad scenes and a failed bubble through the command.
bubbly_add_test(test_bubble_scene SOURCES test_bubble_scene.cpp
                LIBS bubbly_framework nlohmann_json::nlohmann_json)
add_dependencies(test_bubble_scene bubbly)
