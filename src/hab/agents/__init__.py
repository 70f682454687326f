"""hab.agents"""
