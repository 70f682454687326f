"""hab.sim"""
