# The running fused damping estimate of one bridge over the crossings identified so far
# (vbi_core.identification.fuse_estimates: the crossings' likelihood curves fused, outliers left
# out; the median of the ok crossings where none has a curve), published latched after each
# crossing; ~/reset on the identifier clears it.
# header.stamp: the last crossing's end on the data's clock; header.frame_id: "bridge".

std_msgs/Header header

string bridge_id

# fused damping ratio [-] (NaN while no crossing was accepted), its 90 % interval [-] (NaN where
# not computed), the sample standard deviation and the robust spread (1.4826 MAD) of the accepted
# crossings [-]
float64 damping
float64 interval_low
float64 interval_high
float64 std
float64 spread

# crossings accepted (status ok), of low confidence, rejected
uint32 n_used
uint32 n_low_confidence
uint32 n_rejected
