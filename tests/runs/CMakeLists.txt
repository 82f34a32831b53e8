mrnav_test(runs_sweep_plan_test LABEL unit SOURCES sweep_plan_test.cpp LINKS mrnav::runs)
mrnav_test(runs_sweep_statistics_test LABEL unit SOURCES sweep_statistics_test.cpp LINKS mrnav::runs)
mrnav_test(runs_process_pool_test LABEL unit SOURCES process_pool_test.cpp LINKS mrnav::runs)
