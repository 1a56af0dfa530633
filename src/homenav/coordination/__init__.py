"""homenav.coordination"""
