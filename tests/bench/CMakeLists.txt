# test_bench: the `vcmp bench` CLI and, when OMPL is found, the OMPL baseline itself.
if(TARGET vcmp_ompl)
  vcmp_test(bench vcmp_ompl)
else()
  vcmp_test(bench)
endif()
