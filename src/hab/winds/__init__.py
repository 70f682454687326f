"""hab.winds"""
