"""The approach-road calibration and the crossing's location, beside the six steps (issue 24
item 8): the vehicle fitted on the road before the bridge (:mod:`.fit`, its problem
:mod:`.approach_problem` and covariance :mod:`.uncertainty`), the bridge located against the
wheels (:mod:`.location`, :mod:`.shifted`, :mod:`.projection`, :mod:`.position_share`), its
stiffness refitted (:mod:`.stiffness`), noisy odometry smoothed (:mod:`.odometry`), and the
calibrated chain that runs them around the six steps (:mod:`.chain`, its options :mod:`.options`
and what it reports :mod:`.result`). Nothing is imported here: the six steps import
:mod:`.result` (a crossing's estimate carries its calibration) without the rest.
"""
