set terminal svg size 1100,800 dynamic font "sans,11"
set output "docs/speed-vs-accuracy/chart.svg"
set multiplot layout 2,2 title "Speed against accuracy: quick reference silo (D = 6 d, N = 5000), quick study"
set logscale x
set grid
set key top right
set title "Time step: collisions (pair, 3 m/s head-on, 16 phases)"
set xlabel "steps per simulated second (1/dt)"
set ylabel "restitution error against the ODE (rms, %)"
set logscale y
plot "docs/speed-vs-accuracy/collisions_pair3.dat" u 2:3 w lp pt 7 t "e_eff error", \
     "docs/speed-vs-accuracy/collisions_pair3.dat" u ($1==1e-5?$2:1/0):3 w p pt 6 ps 3 lw 2 t "default dt"
unset logscale y
set title "Time step: silo observables against the finest dt"
set xlabel "wall seconds per simulated second (2 cores)"
set ylabel "|bias| (%), error bars 1 sigma"
plot "docs/speed-vs-accuracy/dt.dat" u ($2*0.97):4:5 w yerrorbars pt 7 t "flow rate", \
     "docs/speed-vs-accuracy/dt.dat" u 2:6:7 w yerrorbars pt 5 t "phi", \
     "docs/speed-vs-accuracy/dt.dat" u ($2*1.03):8:9 w yerrorbars pt 9 t "Gamma*", \
     "docs/speed-vs-accuracy/dt.dat" u ($10==1?$2:1/0):(0) w p pt 2 ps 2 t "Pareto front", \
     "docs/speed-vs-accuracy/dt.dat" u ($1==1e-5?$2:1/0):(0) w p pt 6 ps 3 lw 2 t "default"
set title "Recording stride: Gamma* of every k-th frame (paired)"
set xlabel "bytes of consecutive recording per simulated second"
set ylabel "|Gamma* bias| (%)"
plot "docs/speed-vs-accuracy/stride.dat" u 2:3:4 w yerrorbars pt 7 t "Gamma*", "" u 2:3:(sprintf("%d", $1)) w labels offset 1.5,0.8 notitle, \
     "docs/speed-vs-accuracy/stride.dat" u ($5==1?$2:1/0):3 w p pt 2 ps 2 t "Pareto front", \
     5 w l dt 2 t "5 % bias"
unset logscale x
set title "Neighbour skin and sort interval: cost only (states bitwise equal)"
set xlabel "setting"
set ylabel "particle-steps per second"
set style data histogram
set style fill solid 0.6
set xtics rotate by -30
plot "docs/speed-vs-accuracy/neighbour.dat" u 2:xtic(1) t "particle-steps/s"
unset multiplot
