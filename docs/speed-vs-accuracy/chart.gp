set terminal svg size 1100,820 dynamic noenhanced font "sans,11"
set output "docs/speed-vs-accuracy/chart.svg"
set multiplot layout 2,2 title "Speed against accuracy: the quick reference silo (D = 6 d, N = 5000, planar), quick study"
set grid
set key top right
set title "Time step: head-on pair collisions at 3 m/s (16 phases)"
set logscale xy
set xlabel "cost: steps per simulated second (1/dt)"
set ylabel "restitution error against the contact ODE (rms, %)"
set arrow 1 from first 1/5.05e-5, graph 0 to first 1/5.05e-5, graph 1 nohead dt 2 lc "red"
set label 1 "refused above" at first 1/5.05e-5, graph 0.92 right offset -0.5,0 tc "red"
plot "docs/speed-vs-accuracy/collisions_pair3.dat" u 2:3 w lp pt 7 t "restitution error",      "docs/speed-vs-accuracy/collisions_pair3.dat" u (abs($1-1e-5)<1e-12?$2:1/0):3 w p pt 6 ps 3 lw 2 t "default dt = 1e-5 s"
unset arrow 1
unset label 1
unset logscale y
set title "Time step: silo observables against the finest dt (3 seeds)"
set xlabel "cost: wall seconds per simulated second (2 threads)"
set ylabel "bias (%), error bars 1 sigma"
plot "docs/speed-vs-accuracy/dt.dat" u ($2*0.97):4:5 w yerrorbars pt 7 t "flow rate",      "docs/speed-vs-accuracy/dt.dat" u 2:6:7 w yerrorbars pt 5 t "phi",      "docs/speed-vs-accuracy/dt.dat" u ($2*1.03):8:9 w yerrorbars pt 9 t "Gamma*",      "docs/speed-vs-accuracy/dt.dat" u 2:(-16):(sprintf("%g s%s", $1, $10==1 ? " (front)" : "")) w labels rotate by 90 left notitle,      "docs/speed-vs-accuracy/dt.dat" u (abs($1-1e-5)<1e-12?$2:1/0):(0) w p pt 6 ps 3 lw 2 t "default"
set title "Recording stride: Gamma* of every k-th frame, paired with stride 1"
set xlabel "cost: bytes of consecutive recording per simulated second"
set ylabel "Gamma* bias (%), error bars 1 sigma"
set arrow 2 from graph 0, first -5 to graph 1, first -5 nohead dt 2 lc "red"
set label 2 "-5 %" at graph 0.02, first -5 offset 0,0.7 tc "red"
plot "docs/speed-vs-accuracy/stride.dat" u 2:3:4 w yerrorbars pt 7 t "Gamma*",      "" u 2:3:(sprintf("%d", $1)) w labels offset 1.2,0.9 notitle,      "" u ($1==1?$2:1/0):3 w p pt 6 ps 3 lw 2 t "default"
unset arrow 2
unset label 2
unset logscale x
set title "Neighbour skin and sort interval: cost only (every state bitwise equal)"
set xlabel ""
set ylabel "particle-steps per second (median of rounds)"
set yrange [0:*]
set style data histogram
set style fill solid 0.6
set xtics rotate by -30
plot "docs/speed-vs-accuracy/neighbour.dat" u 2:xtic(1) t "particle-steps/s"
unset multiplot
