// The paper's reported figures (shared/paper, section V), for reports that print ours beside them.
// Criteria by evaluator name; figures in % unless noted.
#pragma once

#include <map>
#include <string>
#include <utility>

namespace prefmarl::paper {

// Table II: held-out preference accuracy of the GNN-GRU, (team level, agent level).
inline const std::map<std::string, std::pair<double, double>> kTable2 = {
    {"in_circle", {99.9, 99.9}}, {"crossing", {80.6, 99.3}}, {"assignment", {84.0, 94.7}}};

// Table III: task success and preference satisfaction, base and fine-tuned (mean over seeds).
struct Table3Row {
  double base_success, base_preference, tuned_success, tuned_preference;
};
inline const std::map<std::string, Table3Row> kTable3 = {{"in_circle", {85.30, 67.73, 84.73, 72.41}},
                                                        {"crossing", {85.30, 38.57, 89.53, 44.99}},
                                                        {"assignment", {85.30, 51.63, 88.67, 59.86}}};

// Table IV: Pearson's r of the original and the feedback reward, and its p-value (not in %).
inline const std::map<std::string, std::pair<double, double>> kTable4 = {
    {"in_circle", {-0.2195, 0.0282}}, {"crossing", {0.3139, 0.0014}}, {"assignment", {0.2048, 0.0409}}};

// Table V: agent-level GNN-GRU accuracy under label noise, by (criterion, noise in %).
inline const std::map<std::pair<std::string, int>, double> kTable5 = {
    {{"in_circle", 0}, 99.9}, {{"crossing", 0}, 99.3}, {{"assignment", 0}, 94.7},
    {{"in_circle", 1}, 99.6}, {{"crossing", 1}, 97.6}, {{"assignment", 1}, 92.5},
    {{"in_circle", 5}, 99.8}, {{"crossing", 5}, 97.2}, {{"assignment", 5}, 91.4},
    {{"in_circle", 10}, 99.0}, {{"crossing", 10}, 95.0}, {{"assignment", 10}, 91.0}};

}  // namespace prefmarl::paper
