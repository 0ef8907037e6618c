# The paper's validation numbers (Section III), shown beside ours by `hopper-plan TASK --validate`.
obstacle:   {com_rmse: [6.6216e-4, 7.9697e-4, 0.0066], theta: 0.2941}
gap:        {com_rmse: [0.0042, 0.0121, 0.0129],       theta: 0.1633}
somersault: {com_rmse: [1.4259e-4, 2.4917e-4, 0.0015], theta: 0.3127}
