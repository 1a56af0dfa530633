"""homenav.search"""
