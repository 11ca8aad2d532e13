find_package(GTest REQUIRED)
include(GoogleTest)

add_executable(jamdem_tests
  support.cpp
  test_two_spheres.cpp
  test_forces.cpp
  test_near_rows.cpp
  test_records.cpp
  test_conservation.cpp
  test_affine.cpp
  test_observables.cpp
  test_rattlers.cpp
  test_cells.cpp
  test_profile.cpp
  test_determinism.cpp
  test_resume.cpp
  test_disk_faults.cpp
  test_events.cpp
  test_contact_set.cpp
  test_snapshots.cpp
  test_analysis.cpp
  test_force_pass_choice.cpp
  test_skin_rule.cpp
  test_thread_tuner.cpp
  test_blow_up.cpp
  test_plan.cpp
  test_campaign.cpp
  test_isa_paths.cpp
  test_checkpoint_format.cpp
  test_time_step.cpp
  test_branch.cpp
  test_legs.cpp
  test_growth.cpp
  test_quasistatic.cpp
  test_pass_timing.cpp
  test_lammps_data.cpp
  test_fuzz_inputs.cpp)
target_link_libraries(jamdem_tests PRIVATE jamdem_core GTest::gtest_main)
target_compile_definitions(jamdem_tests PRIVATE JAMDEM_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
                                                JAMDEM_BINARY="$<TARGET_FILE:jamdem>")
add_dependencies(jamdem_tests jamdem)
# Passive waiting: ctest -j runs several multi-threaded tests on few cores,
# where spinning OpenMP barriers would starve each other.
set(test_environment ENVIRONMENT "OMP_WAIT_POLICY=PASSIVE")
gtest_discover_tests(jamdem_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-IsaPaths.*" PROPERTIES ${test_environment})
# Its runs take two threads, and beside another test on two cores they wait
# on the descheduled one at every step: 145 s instead of 28 alone (Zen 1).
gtest_discover_tests(jamdem_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "IsaPaths.*"
                     PROPERTIES ${test_environment} PROCESSORS 2)
# The determinism tests again with the default policy, which spins at
# barriers before it sleeps: the spinning path is the one users run.
# Alone (RUN_SERIAL), so that no other test's threads compete with the spin.
gtest_discover_tests(jamdem_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "Determinism.*" TEST_SUFFIX ".default_wait"
                     PROPERTIES ENVIRONMENT_MODIFICATION "OMP_WAIT_POLICY=unset:" RUN_SERIAL TRUE)

# End-to-end tests of the binary: bad input is refused with a clear message.
add_executable(jamdem_cli_tests test_cli.cpp)
target_link_libraries(jamdem_cli_tests PRIVATE GTest::gtest_main)
target_include_directories(jamdem_cli_tests PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(jamdem_cli_tests PRIVATE JAMDEM_BINARY="$<TARGET_FILE:jamdem>"
                                                    JAMDEM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
add_dependencies(jamdem_cli_tests jamdem)
gtest_discover_tests(jamdem_cli_tests DISCOVERY_TIMEOUT 60 PROPERTIES ${test_environment})

# Each ISA path's kernel objects define no symbol outside their namespace
# (kernels/isa_kernels.hpp): no copy of shared code compiled for AVX-512 or
# AVX2 can end up in the baseline engine (tests/check_isa_symbols).
get_property(isa_paths GLOBAL PROPERTY JAMDEM_ISA_PATHS)
foreach(isa ${isa_paths})
  add_test(NAME isa.KernelsOf_${isa}_StayInTheirNamespace
           COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/check_isa_symbols isa_${isa} $<TARGET_OBJECTS:jamdem_isa_${isa}>
           COMMAND_EXPAND_LISTS)
endforeach()
# And the linked binary holds AVX instructions in those kernels only.
if(NOT JAMDEM_NATIVE)
  add_test(NAME isa.BaselineCodeHoldsNoAvxInstruction
           COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/check_isa_symbols --binary $<TARGET_FILE:jamdem>)
endif()

# What a user opens: the snapshots' XDMF index for ParaView, and every figure
# of tools/plot.py (Debian's Python with h5py and matplotlib, from tools/setup).
add_test(NAME outputs.XdmfAndFigures
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/check_outputs.py $<TARGET_FILE:jamdem> ${CMAKE_SOURCE_DIR})
set_tests_properties(outputs.XdmfAndFigures PROPERTIES ${test_environment})
# ParaView's own reader, where pvpython is installed (a skip in ctest's
# summary where it is not: Debian's paraview is too large for CI).
add_test(NAME outputs.ParaViewReadsTheSnapshots
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/check_outputs.py $<TARGET_FILE:jamdem> ${CMAKE_SOURCE_DIR} --paraview)
set_tests_properties(outputs.ParaViewReadsTheSnapshots PROPERTIES SKIP_RETURN_CODE 77 ${test_environment})
# tools/linear_response.py: its Hessian against finite differences, and the
# engine's velocities under slow compression against the packing's linear
# elastic response (N = 300, about 10 s).
add_test(NAME outputs.SlowCompressionFollowsTheLinearResponse
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/check_linear_response.py $<TARGET_FILE:jamdem> ${CMAKE_SOURCE_DIR})
set_tests_properties(outputs.SlowCompressionFollowsTheLinearResponse PROPERTIES ${test_environment})
# tools/event_precursors.py: its softest mode against a dense eigensolver,
# and on the engine's events (N = 300, about 10 s) the waits' two ends, the
# softening across them and the events' start along the softest mode.
add_test(NAME outputs.EventsStartAlongTheSoftestMode
         COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/check_event_precursors.py $<TARGET_FILE:jamdem> ${CMAKE_SOURCE_DIR})
set_tests_properties(outputs.EventsStartAlongTheSoftestMode PROPERTIES ${test_environment})
# A check of an analysis tool (tools/, bench/) on synthetic data of known
# answers, with Debian's Python; no binary needed.
function(tool_check name script)
  add_test(NAME outputs.${name} COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tests/${script} ${CMAKE_SOURCE_DIR})
endfunction()
# tools/event_stats.py on synthetic campaigns: Poisson, clustered and regular
# events give the waiting-strain CV, triggering ratio and centre distances
# each should (about 20 s).
tool_check(EventStatsTellPoissonFromClusteredEvents check_event_stats.py)
# bench/ensemble_compare.py's t and KS p values against tables (seconds).
tool_check(EnsembleCompareMatchesTheTables check_ensemble_compare.py)
# tools/jamming_vs_preparation.py on a synthetic campaign of known jamming
# points (seconds).
tool_check(JammingAgainstPreparationRate check_jamming_vs_preparation.py)

# tools/rate_independence.py on synthetic runs: pairs from one state (one
# seed, or a branch and its parent) against pairs from two (seconds).
tool_check(RateIndependenceTellsOneStateFromTwo check_rate_independence.py)

# tools/paper_statements.py on synthetic runs of known K baseline, B onset,
# events, phi_J shifts and state lines (seconds).
tool_check(PaperStatementsFromSummariesAndEvents check_paper_statements.py)

# tools/event_clusters.py on synthetic events of known spatial clusters,
# one across a periodic face (seconds).
tool_check(EventClustersAcrossThePeriodicFaces check_event_clusters.py)

# A campaign through a real one-node SLURM cluster (started and stopped by the
# test, as root; tests/slurm/): every array task is signalled before its
# one-minute limit, requeues itself, and ends bitwise equal to the local pool.
add_test(NAME slurm.CampaignArrayRequeuesItselfToTheEnd
         COMMAND ${CMAKE_SOURCE_DIR}/tests/slurm/test-campaign-requeue $<TARGET_FILE:jamdem> ${CMAKE_SOURCE_DIR})
# COST: start it first, so that the rest of the suite runs beside it.
# TIMEOUT: the test's own 20-minute limit on the array, which says why it
# failed, and the local pool's run of the same plan after it (the test sizes
# the runs from the host's measured speed: 235 s in all alone on a Zen 1
# host).
set_tests_properties(slurm.CampaignArrayRequeuesItselfToTheEnd PROPERTIES TIMEOUT 1800 COST 10000 ${test_environment})
