"""hab.winds: the wind cubes built from the raw data, and the readers the simulator samples.

Holds the 250 m binning, nearest-neighbour horizontal fill and Gaussian smoothing of the synthetic
cube (`binning`, `horizontal`, `smoothing`, `synthetic`), the forecast cube (`forecast`), the cube
format (`cube`), the fast readers (`lookup`), a month's data (`month`) and model variation.

May import: hab.sources, hab.core.
"""
