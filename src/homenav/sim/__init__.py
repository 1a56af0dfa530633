"""homenav.sim"""
