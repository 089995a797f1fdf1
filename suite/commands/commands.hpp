// The fdpi subcommands. Each returns the process exit code; usage problems throw
// UsageError (exit 2).
#pragma once
#include <string>
#include <vector>

namespace fdpi::suite {

int cmd_envs(const std::vector<std::string>& args);
int cmd_play(const std::vector<std::string>& args);
int cmd_scripted_table(const std::vector<std::string>& args);
int cmd_run(const std::vector<std::string>& args);
int cmd_algos(const std::vector<std::string>& args);
int cmd_status(const std::vector<std::string>& args);
int cmd_analyze(const std::vector<std::string>& args);
int cmd_suite(const std::vector<std::string>& args);
// fdpi suite list | show | import (suite/commands/suite_list.cpp)
int suite_list();
int suite_show(const std::string& name);
int suite_import(const std::vector<std::string>& args);
// fdpi suite merge | status | slurm (suite/commands/suite_cluster.cpp)
int suite_merge(const std::vector<std::string>& args);
int suite_status(const std::vector<std::string>& args);
int suite_slurm(const std::vector<std::string>& args);
int cmd_report(const std::vector<std::string>& args);
int cmd_regress(const std::vector<std::string>& args);
int cmd_observe(const std::vector<std::string>& args);

}  // namespace fdpi::suite
