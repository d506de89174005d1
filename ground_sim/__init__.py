"""pinpoint ground simulation: truth model, software-in-the-loop harness, Monte Carlo, reports.

ground_sim drives flightsw only through its public flight interface and may use the
shared frames/attitude and vehicle libraries of flightsw.
"""
