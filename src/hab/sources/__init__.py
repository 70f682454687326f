"""hab.sources"""
