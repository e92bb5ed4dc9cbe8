"""The 2-D toy of the paper's Fig. 2: exact and learned denoisers of Gaussians, and the toy run that composes them."""
