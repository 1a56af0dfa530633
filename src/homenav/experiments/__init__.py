"""homenav.experiments"""
