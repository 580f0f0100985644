// NPSS, the normalised power spectrum similarity of Gopalakrishnan et al. (CVPR 2019): per dimension
// (joint coordinate) the earth mover's distance between the normalised power spectra of the ground
// truth and the prediction over a time range, averaged with the ground truth's power as the weight.
// 0 for identical motions; larger is less alike. Kept as a sum and a weight so that items (and
// shards) combine exactly as the paper's average over all sequences.
#pragma once
#include <span>

namespace mdmp {

struct npss_sum {
    double weighted_emd = 0; // Σ_d P_d · EMD_d
    double power = 0;        // Σ_d P_d (P_d: total power of the ground truth's dimension d)
    void add(const npss_sum & o) { weighted_emd += o.weighted_emd, power += o.power; }
    double value() const { return power > 0 ? weighted_emd / power : 0.0; }
};

// gt and pred: [L, D] (frames, dimensions), L ≥ 1. Full DFT of every dimension (the paper's np.fft.fft),
// power |X_k|², normalised to sum 1, EMD = Σ_k |CDF_pred(k) − CDF_gt(k)|.
npss_sum npss(std::span<const float> gt, std::span<const float> pred, int frames, int dims);

} // namespace mdmp
