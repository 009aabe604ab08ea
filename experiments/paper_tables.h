// The published numbers of the paper (../shared/paper, Tables 1-3), typed in
// from its text, for reports that put measured results beside them.
#ifndef CROWDRL_EXPERIMENTS_PAPER_TABLES_H_
#define CROWDRL_EXPERIMENTS_PAPER_TABLES_H_

#include <vector>

namespace crowdrl::experiments {

// SR and ITR in %, NT in s, PL in m, SD in m; NaN where the paper has none.
struct PaperRow {
  const char* method;
  int humans;  // 20 in Tables 1 and 3
  double sigma, lambda;  // Table 3 only (else NaN)
  double sr, nt, pl, itr, sd;
};

// Table 1 (20 humans, ORCA pedestrians), in the paper's row order.
const std::vector<PaperRow>& PaperTable1();
// Table 2: "GST + HH Attn", "TGRF", "Ours" at 30, 25, 20, 15, 10 humans.
const std::vector<PaperRow>& PaperTable2();
// Table 3: sigma x lambda of the adaptive reward at 20 humans (the paper does
// not say which network; its sigma 8, lambda 0.1 cell matches no Table 1 row).
const std::vector<PaperRow>& PaperTable3();

// The Table 1 row a crowdrl run corresponds to, from policy.kind,
// env.predictor and reward.kind: e.g. "Const vel + HH Attn With Ours",
// "TGRF"; nullptr when the paper has no such row.
const PaperRow* PaperTable1Row(const char* method);

}  // namespace crowdrl::experiments

#endif  // CROWDRL_EXPERIMENTS_PAPER_TABLES_H_
