"""homenav.plotting"""
