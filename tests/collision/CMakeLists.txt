# Collision tests: FCL 0.7 is the independent reference for every primitive pair and whole-robot checks.
find_package(fcl REQUIRED)
vcmp_test(collision fcl nlohmann_json::nlohmann_json)
