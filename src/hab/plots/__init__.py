"""hab.plots"""
