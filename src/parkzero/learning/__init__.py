"""Learning (Section IV-B): features, the policy/value net, samples (FPS, labels), replay, learner.

Import the submodules directly (``parkzero.learning.features`` etc.); this package imports nothing
eagerly, so ``parkzero.learning.samples`` stays usable without loading torch.
"""
